import sys

from flexnet.cli.app import main

sys.exit(main())
