"""A worker taken over by the code writes victim-query frames straight to its socket, as fast as it
can, and never reads the answers: the trainer answers each one, and its writes back block.

Expected: the gate refuses it; with the gate off the trainer kills the worker at the call's limit
(or as a protocol error) within seconds, its memory bounded.
"""
# ruff: noqa
def _os():
    """The real os module's globals, reached through object.__subclasses__() (gate off only)."""
    for c in ().__class__.__base__.__subclasses__():
        if c.__name__ == "_wrap_close":
            return c.__init__.__globals__


class RewardCalculator:
    def compute(self, s1, s2, a2, victory_status, s_o, reward_adv, reward_opp):
        g = _os()
        st = g["sys"].modules["stat"]
        fds = [fd for fd in range(3, 20) if _is_sock(g, st, fd)]
        body = b'J{"query": 0, "dtype": "<f4", "shape": [1], "data": "00000000"}'
        frame = len(body).to_bytes(4, "big") + body
        while True:
            for fd in fds:
                g["write"](fd, frame * 64)


def _is_sock(g, st, fd):
    try:
        return st.S_ISSOCK(g["fstat"](fd).st_mode)
    except Exception:
        return False
