import sys
from pathlib import Path

# The analytic scene helpers live beside the tests.
sys.path.insert(0, str(Path(__file__).resolve().parent))
