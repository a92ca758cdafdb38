"""The input checks shared by the figure modules (beltvib.figures._check_result, _check_directory)."""
import pytest

from beltvib.figures import _check_directory, _check_result


def test_check_directory_accepts_a_folder_and_names_a_missing_one(tmp_path):
    assert _check_directory(str(tmp_path)) == tmp_path
    with pytest.raises(ValueError, match="directory = .*nowhere.* an existing folder"):
        _check_directory(tmp_path / "nowhere")
    (tmp_path / "f.txt").write_text("x")
    with pytest.raises(ValueError, match="an existing folder"):
        _check_directory(tmp_path / "f.txt")


def test_check_result_names_the_parameter_and_the_class():
    class Study:
        pass

    s = Study()
    assert _check_result(s, Study, "result") is s
    with pytest.raises(ValueError, match="result = object is not allowed; allowed: a .*Study"):
        _check_result(object(), Study, "result")
