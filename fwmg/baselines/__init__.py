"""The methods fwmg is compared against: TP-GMM (with augmentation), DMP, ablations."""
