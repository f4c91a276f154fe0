import sys

from services.store.main import main

if __name__ == "__main__":  # not when a spawned child process imports it
    sys.exit(main())
