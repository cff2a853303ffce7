"""``python -m controller walk ...`` is ``saddlewalk walk ...``."""

from controller.cli import main

raise SystemExit(main())
