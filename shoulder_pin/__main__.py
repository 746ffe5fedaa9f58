"""``python -m shoulder_pin``: the same as the ``shoulder-pin`` command."""

import sys

from shoulder_pin.cli import main

sys.exit(main())
