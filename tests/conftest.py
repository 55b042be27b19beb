import os
import sys

HERE = os.path.dirname(__file__)
sys.path.insert(0, HERE)  # tests/paper_forms.py
sys.path.insert(0, os.path.dirname(HERE))  # the checkout (derive/, generated/, shellbuckle/)
