"""``python -m pathctl`` runs the command line."""

from pathctl.app.cli import main

raise SystemExit(main())
