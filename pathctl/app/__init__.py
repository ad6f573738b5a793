"""The application layer on top of the library: TOML scenarios and the registries of their keys,
the ``pathctl`` command line, sweeps, the robustness study, comparison tables and the paper's
reproduction. Nothing below this layer knows TOML."""
