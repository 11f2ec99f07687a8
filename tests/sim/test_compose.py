"""compose() takes a scene's name: given anything else it says so in one line."""
from __future__ import annotations

import dataclasses

import pytest

from handoverkit.core.errors import ConfigError
from handoverkit.sim.scenes import SCENES, compose


def test_a_config_instead_of_a_name_is_one_line_pointing_at_replace():
    config = SCENES.get("pinch-banana")
    with pytest.raises(ConfigError) as info:
        compose(config)  # type: ignore[arg-type]
    assert str(info.value) == ("compose() takes a registered scene name (see SCENES.names()); got a SceneConfig: "
                               "use dataclasses.replace(config, ...) to change a config")
    # ... and what it points at works.
    assert dataclasses.replace(config, object="orange").object == "orange"


def test_another_type_is_named_without_its_value():
    with pytest.raises(ConfigError, match=r"got a value of type int$"):
        compose(3)  # type: ignore[arg-type]


def test_a_name_still_composes():
    assert compose("pinch-banana", object="orange").object == "orange"
