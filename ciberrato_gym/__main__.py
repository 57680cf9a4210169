"""``python -m ciberrato_gym`` is the ``ciberrato-gym`` command."""

import sys

from .cli import main

sys.exit(main())
