import sys

from flexnet.cli.entry import main

sys.exit(main())
