"""What a person looks at: matplotlib figures of a run (:mod:`pathctl.viz.plots`) and its meshcat
playback, live on 127.0.0.1 or as one self-contained HTML file (:mod:`pathctl.viz.viewer`). Imported
on demand, so that the core does not load matplotlib or meshcat."""
