"""The live ride: a tuned MCA online at the robot controller's cycle over KUKA RSI (trajectory PC,
robot simulator, recorded rides).  Imports ``mcas`` and ``studies``, never ``service``."""
