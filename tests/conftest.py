import os

import matplotlib

matplotlib.use("Agg")
os.environ.setdefault("CI", os.environ.get("CI", ""))
