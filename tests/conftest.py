import os

from hypothesis import settings

settings.register_profile("ci", deadline=None, derandomize=True, max_examples=50)
if os.environ.get("CI"):
    settings.load_profile("ci")
