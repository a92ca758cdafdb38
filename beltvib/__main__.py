"""``python -m beltvib``: see :mod:`beltvib.cli`."""
from .cli import main

raise SystemExit(main())
