import sys

from services.viz.main import main

sys.exit(main())
