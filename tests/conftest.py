import os

import pytest

from piga_fmu import DEFAULT_FMU, PigaFmu


@pytest.fixture(scope="session")
def fmu():
    if not os.path.exists(DEFAULT_FMU):
        pytest.fail(f"{DEFAULT_FMU} is missing: run `make fmu` (make test builds it)")
    f = PigaFmu(DEFAULT_FMU)
    yield f
    f.close()


class LogCapture:
    """Collects (status, category, message) from the FMU's logger."""

    def __init__(self):
        self.records = []

    def __call__(self, status, category, message):
        self.records.append((status, category, message))

    def text(self):
        return "\n".join(m for _, _, m in self.records)


@pytest.fixture
def log():
    return LogCapture()
