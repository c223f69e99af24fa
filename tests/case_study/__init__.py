"""End to end: the paper's runs and the BlueROV2 setups, with the outcomes they must show."""
