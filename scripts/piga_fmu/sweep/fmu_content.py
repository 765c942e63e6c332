"""The FMU as content: what a task carries instead of a path, so that workers need no shared
file system.

The driver reads the FMU once into an FmuContent (its bytes, named by their SHA-256); on a
dask cluster it is scattered once to every worker under the key fmu-<sha256> (workers that
join later fetch it from a peer), and each worker process writes and unpacks it once into a
temporary directory of its own (get_fmu).
"""
import atexit
import hashlib
import io
import os
import shutil
import tempfile
import threading
import zipfile
from dataclasses import dataclass, field

from fmpy import read_model_description

from .. import PigaFmu


@dataclass(frozen=True)
class FmuContent:
    """The bytes of an FMU file and their SHA-256 (hex)."""
    sha256: str
    data: bytes = field(repr=False)

    @classmethod
    def read(cls, fmu):
        """The content of the FMU at path `fmu` (an FmuContent is returned as it is)."""
        if isinstance(fmu, FmuContent):
            return fmu
        with open(fmu, "rb") as f:
            data = f.read()
        return cls(hashlib.sha256(data).hexdigest(), data)

    @property
    def key(self):
        """The dask key it is scattered under: equal content, equal key."""
        return f"fmu-{self.sha256}"


def model_description(fmu):
    """fmpy's model description of an FMU given as a path or an FmuContent."""
    if isinstance(fmu, FmuContent):
        return read_model_description(io.BytesIO(fmu.data))
    return read_model_description(fmu)


def fmu_fingerprint(fmu):
    """Identity of an FMU's content (model description and binaries, not the zip's time
    stamps): the first 12 hex digits of a SHA-256. fmu: a path or an FmuContent."""
    h = hashlib.sha256()
    with zipfile.ZipFile(io.BytesIO(FmuContent.read(fmu).data)) as z:
        for name in sorted(z.namelist()):
            if name == "modelDescription.xml" or name.startswith("binaries/"):
                h.update(name.encode())
                h.update(z.read(name))
    return h.hexdigest()[:12]


# --- in the worker: one PigaFmu per content and process ---------------------------------------
_FMU_CACHE = {}
_FMU_LOCK = threading.Lock()


def get_fmu(content):
    """The FMU of an FmuContent, unpacked once per process into a temporary directory of its
    own (fmpy objects are not picklable, and unpacking per run would cost more than a short
    run); removed when the process exits."""
    with _FMU_LOCK:
        fmu = _FMU_CACHE.get(content.sha256)
        if fmu is None:
            if hashlib.sha256(content.data).hexdigest() != content.sha256:
                raise ValueError(f"FMU content does not match its SHA-256 {content.sha256}")
            tmp = tempfile.mkdtemp(prefix=f"piga_sweep_{content.sha256[:12]}_")
            path = os.path.join(tmp, f"{content.sha256[:12]}.fmu")
            with open(path, "wb") as f:
                f.write(content.data)
            fmu = PigaFmu(path)
            _FMU_CACHE[content.sha256] = fmu
            atexit.register(shutil.rmtree, tmp, ignore_errors=True)
            atexit.register(fmu.close)
        return fmu


def cached_fmus():
    """{sha256: path of the FMU file written} of the FMUs this process has unpacked."""
    with _FMU_LOCK:
        return {sha: fmu.path for sha, fmu in _FMU_CACHE.items()}
