import sys

from mjwalker.cli import main

sys.exit(main())
