import sys

from services.grounding.main import main

sys.exit(main())
