"""``python -m uvms_pin.campaign CAMPAIGN.yaml [options]`` = ``uvms-pin sweep ...``."""

import sys

from .sweep_command import main

if __name__ == "__main__":
    sys.exit(main())
