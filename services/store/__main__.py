import sys

from services.store.main import main

sys.exit(main())
