"""``python -m bcm``: the command-line interface (see :mod:`bcm.cli`)."""

from .cli import main

raise SystemExit(main())
