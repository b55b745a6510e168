"""Optional dependencies: a missing one is a one-line user error naming the extra."""
from __future__ import annotations

import pytest

from wectune._optional import require
from wectune.errors import ConfigError


def test_present_module_is_returned():
    import json

    assert require("json", "none", "a test") is json


def test_missing_module_names_the_extra():
    with pytest.raises(ConfigError) as info:
        require("wectune_no_such_module", "sweep", "wectune sweep")
    msg = str(info.value)
    assert "pip install 'wectune[sweep]'" in msg and "wectune sweep" in msg
    assert "\n" not in msg
