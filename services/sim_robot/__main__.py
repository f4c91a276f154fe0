import sys

from services.sim_robot.main import main

sys.exit(main())
