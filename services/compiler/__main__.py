import sys

from services.compiler.main import main

sys.exit(main())
