import sys

from can_bridge.cli import main

sys.exit(main())
