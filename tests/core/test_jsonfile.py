import pytest

from handoverkit.core.errors import SensorError
from handoverkit.core.jsonfile import read_format_json


@pytest.mark.parametrize("text, message", [
    (None, "missing camera file"),
    ('{"format": "x/1"', "is not valid JSON"),
    ("[1, 2]", "format 'list', expected 'x/1'"),
    ('{"format": "y/1"}', "format 'y/1', expected 'x/1'"),
])
def test_bad_files_get_one_line_errors_of_the_callers_type(tmp_path, text, message):
    path = tmp_path / "f.json"
    if text is not None:
        path.write_text(text)
    with pytest.raises(SensorError, match=message) as exc:
        read_format_json(path, "x/1", SensorError, what="camera file")
    assert "\n" not in str(exc.value)


def test_a_good_file_is_returned(tmp_path):
    (tmp_path / "f.json").write_text('{"format": "x/1", "a": 2}')
    assert read_format_json(tmp_path / "f.json", "x/1", SensorError) == {"format": "x/1", "a": 2}
