"""The input checks shared by the figure modules (beltvib.figures.check_result, check_directory)."""
import pytest

from beltvib.figures import check_directory, check_result


def test_check_directory_accepts_a_folder_and_names_a_missing_one(tmp_path):
    assert check_directory(str(tmp_path)) == tmp_path
    with pytest.raises(ValueError, match="directory = .*nowhere.* an existing folder"):
        check_directory(tmp_path / "nowhere")
    (tmp_path / "f.txt").write_text("x")
    with pytest.raises(ValueError, match="an existing folder"):
        check_directory(tmp_path / "f.txt")


def test_check_result_names_the_parameter_and_the_class():
    class Study:
        pass

    s = Study()
    assert check_result(s, Study, "result") is s
    with pytest.raises(ValueError, match="result = object is not allowed; allowed: a .*Study"):
        check_result(object(), Study, "result")
