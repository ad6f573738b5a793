"""``python -m pathctl`` runs the command line."""

from pathctl.cli import main

raise SystemExit(main())
