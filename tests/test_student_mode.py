import json
import os
import sys
from pathlib import Path

import pytest
from traitlets.config import Config
from traitlets.config.loader import PyFileConfigLoader

from graspkit import student_mode
from graspkit.exchange import STUDENT_EXCHANGE
from graspkit.student_mode import (
    STAFF_LAB_PLUGINS,
    STAFF_SERVER_EXTENSIONS,
    main,
    write_student_config,
)


def _nbgrader_config(folder: Path) -> Config:
    loader = PyFileConfigLoader("nbgrader_config.py", path=str(folder))
    return loader.load_config()


def test_the_student_config_is_what_nbgrader_reads(tmp_path):
    folder = write_student_config(tmp_path, "graspkit", "/srv/nbgrader/exchange", timeout=90)
    config = _nbgrader_config(folder)
    assert config.CourseDirectory.course_id == "graspkit"
    assert config.Exchange.root == "/srv/nbgrader/exchange"
    assert config.Execute.timeout == 90
    assert dict(config.ExchangeFactory) == STUDENT_EXCHANGE
    page = json.loads((folder / "labconfig" / "page_config.json").read_text())
    assert page["disabledExtensions"] == dict.fromkeys(STAFF_LAB_PLUGINS, True)
    server = json.loads(
        (folder / "jupyter_server_config.d" / student_mode.SERVER_SETTINGS).read_text()
    )
    assert server["ServerApp"]["jpserver_extensions"] == dict.fromkeys(
        STAFF_SERVER_EXTENSIONS, False
    )


def test_the_settings_file_sorts_after_nbgrader_s_own():
    # Jupyter merges jupyter_server_config.d/*.json in sorted order, the later winning.
    assert (
        sorted(["nbgrader.json", student_mode.SERVER_SETTINGS])[-1] == student_mode.SERVER_SETTINGS
    )


def test_a_course_id_is_not_code(tmp_path):
    with pytest.raises(ValueError, match="course_id: expected letters"):
        write_student_config(tmp_path, "x'; import os; '", "/srv/exchange")
    assert not (tmp_path / "nbgrader_config.py").exists()
    folder = write_student_config(tmp_path, "robotics-2027.a", "/srv/it's here")
    assert _nbgrader_config(folder).Exchange.root == "/srv/it's here"


def test_write_config_writes_the_folder_and_starts_nothing(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(os, "execve", lambda *args: pytest.fail(f"started {args}"))
    main(["--write-config", str(tmp_path / "etc"), "--exchange", "/srv/x", "--course-id", "c1"])
    assert _nbgrader_config(tmp_path / "etc").CourseDirectory.course_id == "c1"
    assert "wrote the student mode of c1" in capsys.readouterr().out


def test_a_relative_exchange_is_refused_naming_the_option(tmp_path, capsys):
    with pytest.raises(SystemExit) as stopped:
        main(["--write-config", str(tmp_path), "--exchange", "exchange"])
    assert stopped.value.code == 2
    assert "exchange: expected an absolute path, got 'exchange'" in capsys.readouterr().err
    assert not (tmp_path / "nbgrader_config.py").exists()


def test_graspkit_lab_starts_jupyter_lab_with_the_student_mode_first(tmp_path, monkeypatch):
    started = {}
    monkeypatch.setattr(os, "execve", lambda path, argv, env: started.update(argv=argv, env=env))
    monkeypatch.setenv("JUPYTER_CONFIG_PATH", "/mine")
    folder = tmp_path / "mode"
    main(["--exchange", "/srv/x", "--config-dir", str(folder), "--", "--no-browser", "--config=c"])
    assert started["argv"][0] == str(Path(sys.executable).parent / "jupyter")
    assert started["argv"][1] == "lab"
    assert started["argv"][-2:] == ["--no-browser", "--config=c"]  # JupyterLab's own --config
    assert started["env"]["JUPYTER_CONFIG_PATH"] == os.pathsep.join(
        [str(folder.resolve()), "/mine"]
    )
    assert _nbgrader_config(folder).Exchange.root == "/srv/x"
