import sys

from services.agents.main import main

sys.exit(main())
