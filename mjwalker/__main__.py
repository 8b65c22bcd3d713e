import sys

from mjwalker.app.cli import main

sys.exit(main())
