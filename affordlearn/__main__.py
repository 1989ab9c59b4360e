import sys

from affordlearn.cli import main

sys.exit(main())
