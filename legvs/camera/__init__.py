"""The camera: pinhole intrinsics (normalized <-> pixel coordinates) and calibration
files with their lens undistortion."""
