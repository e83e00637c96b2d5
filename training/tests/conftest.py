import os
import sys

# Make `hdc_training` importable when pytest runs from training/ or from the repository root.
sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
