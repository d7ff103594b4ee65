"""Where a figure or a model comes from: the library versions and the code version."""
import pathlib
import platform
from typing import Dict

import numpy as np

REPO = pathlib.Path(__file__).resolve().parents[2]
CORE = ["src/assisted_living/" + name for name in
        ("features.py", "preprocessing.py", "dbmm.py", "decision.py", "datasets.py",
         "evaluation", "model.py", "classifica_config.py")] + ["config/classifica.yaml"]
"""The recognition core: the files whose changes change a figure."""


def library_versions() -> Dict[str, str]:
    import matplotlib
    import scipy
    import sklearn
    versions = {"python": platform.python_version(), "numpy": np.__version__,
                "scipy": scipy.__version__, "scikit-learn": sklearn.__version__,
                "matplotlib": matplotlib.__version__}
    try:
        import skops
        versions["skops"] = skops.__version__
    except ImportError:
        pass
    return versions


def code_version() -> Dict[str, object]:
    """The feature version and, when run from a git checkout, the commit and whether the
    recognition-core files differ from it (so a figure can be traced to its code)."""
    import subprocess
    from .features import FEATURE_VERSION
    out: Dict[str, object] = {"feature_version": FEATURE_VERSION}
    try:
        out["git_commit"] = subprocess.run(["git", "-C", str(REPO), "rev-parse", "HEAD"], check=True,
                                           capture_output=True, text=True, timeout=10).stdout.strip()
        dirty = subprocess.run(["git", "-C", str(REPO), "status", "--porcelain", "--"] + CORE,
                               check=True, capture_output=True, text=True, timeout=10).stdout
        out["uncommitted_changes"] = sorted(line[3:] for line in dirty.splitlines())
    except (OSError, subprocess.SubprocessError):
        pass
    return out
