"""Space descriptions with Gymnasium's field names, as plain dicts (no
dependency on gymnasium): Box (shape, dtype, low, high), Discrete (n,
start), MultiBinary (n, shape), Dict (spaces)."""


def box(shape, low, high, dtype):
    return {"type": "Box", "shape": tuple(shape), "dtype": dtype,
            "low": low, "high": high}


def observation_space(obs_dim):
    # Every field is scaled to about [-1, 1] (lib/env/env.h, ObsLayout).
    return box((obs_dim,), -1.0, 1.0, "float32")


def action_space(num_gus):
    return {"type": "Dict", "spaces": {
        "pairing": {"type": "MultiBinary", "n": num_gus,
                    "shape": (num_gus,), "dtype": "int8"},
        "velocity": box((3,), -1.0, 1.0, "float64"),
        "power_option": {"type": "Discrete", "n": 4, "start": 1,
                         "shape": (), "dtype": "int64"},
        "bandwidth_option": {"type": "Discrete", "n": 4, "start": 1,
                             "shape": (), "dtype": "int64"},
    }}
