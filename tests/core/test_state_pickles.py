"""No code from a state (issue 22, section 3): a peer adapter's pickled state loads
through a restricted unpickler that admits only the globals its library needs."""

import base64
import io
import json
import pickle

import pytest

import adaptix
from adaptix.adapters.common import StateRefusedError, pack, unpack
from adaptix.adapters.state_pickles import ALLOWED

SPECS = [dict(name="angle_deg", initial=12.0, lower=10.0, upper=25.0, step=0.3),
         dict(name="gain", initial=0.5, lower=0.0, upper=1.0, step=0.05)]
#: Each peer that pickles its library's state, and the state key holding that pickle.
PICKLING_PEERS = [("cma", "es_pickle_b64"), ("bo", "study_pickle_b64"), ("nevergrad:OnePlusOne", "optimizer_pickle_b64")]


class WritesAFile:
    """What an attacker's pickle does: on load, call a function that writes a file."""

    def __init__(self, path):
        self.path = path

    def __reduce__(self):
        return (_write_file, (self.path,))


def _write_file(path):  # stands for os.system & co.: any global that acts when called
    with open(path, "w") as fh:
        fh.write("pwned")


def crafted(payload) -> str:
    return base64.b64encode(pickle.dumps(payload, protocol=pickle.HIGHEST_PROTOCOL)).decode("ascii")


def driven_state(name: str, blocks: int = 5) -> dict:
    adapter = adaptix.make_adapter(name, SPECS, seed=3)
    for i in range(blocks):
        values = adapter.ask()
        adapter.tell(values["gain"] + 0.01 * i)
    return json.loads(json.dumps(adapter.state_dict()))


@pytest.mark.parametrize("name, key", PICKLING_PEERS)
def test_a_crafted_state_that_would_write_a_file_is_refused_and_nothing_runs(tmp_path, name, key):
    target = tmp_path / "written-by-the-state"
    state = driven_state(name)
    state["adapter"][key] = crafted(WritesAFile(target))
    adapter = adaptix.make_adapter(name, SPECS, seed=3)
    with pytest.raises(StateRefusedError, match=r"names test_state_pickles:_write_file.*nothing in it was run"):
        adapter.load_state_dict(state)
    assert not target.exists()
    # The classic one: a state naming os.system is refused before os is even looked up.
    state["adapter"][key] = base64.b64encode(b"cos\nsystem\n(S'touch " + str(target).encode() + b"'\ntR.").decode()
    with pytest.raises(StateRefusedError, match="names os:system"):
        adapter.load_state_dict(state)
    assert not target.exists()


def test_getattr_reaches_only_the_listed_bound_methods(tmp_path):
    import numpy as np

    target = tmp_path / "written-by-the-state"

    class ToFile:  # getattr(array, "tofile")(path): a bound method that writes
        def __reduce__(self):
            return (getattr(np.zeros(1), "tofile"), (str(target),))

    class Randn:  # the pair nevergrad's states do need
        def __reduce__(self):
            return (getattr, (np.random.RandomState(0), "randn"))

    with pytest.raises(StateRefusedError, match="looks up 'tofile' on a numpy:ndarray"):
        unpack(crafted(ToFile()), "nevergrad")
    assert not target.exists()
    assert unpack(crafted(Randn()), "nevergrad")(2).shape == (2,)
    with pytest.raises(StateRefusedError, match="names builtins:getattr"):
        unpack(crafted(Randn()), "cma")  # pycma's states never need getattr at all


@pytest.mark.parametrize("text, problem", [("not base64!", "Error"), (pack([1.0, 2.0])[:-8], "Error"), ("", "EOFError")])
def test_a_state_that_is_no_pickle_is_a_clean_error(text, problem):
    with pytest.raises(StateRefusedError, match=f"the optuna state cannot be read: .*{problem}"):
        unpack(text, "optuna")


@pytest.mark.parametrize("name, key", PICKLING_PEERS)
def test_every_global_a_peers_state_names_is_on_its_list(name, key):
    library = {"cma": "cma", "bo": "optuna"}.get(name, "nevergrad")
    named = set()

    class Listing(pickle.Unpickler):
        def find_class(self, module, attr):
            named.add(f"{module}:{attr}")
            return super().find_class(module, attr)

    Listing(io.BytesIO(base64.b64decode(driven_state(name)["adapter"][key]))).load()
    assert named and named <= ALLOWED[library], sorted(named - ALLOWED[library])
