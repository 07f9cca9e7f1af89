"""``python -m evalapp.cli`` (how ``evalapp up`` starts its worker)."""
import sys

from . import main

sys.exit(main())
