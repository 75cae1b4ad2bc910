"""A small real study result (typical section, nominal part only) shared by the robustness tests."""

import functools

from lft_builders.study.runner import run_study
from lft_builders.study.spec import parse_study


@functools.lru_cache(maxsize=1)
def tiny_study_result():
    """Hodges-Pierce typical section: p-k and p-method at Mach 0.3 and the p-k Mach sweep (one PNG)."""
    spec = parse_study({"study": {"case": "typical-section", "title": "tiny"},
                        "nominal": {"selected_machs": [0.3]}})
    return run_study(spec, parts=("nominal",), lft=False)
