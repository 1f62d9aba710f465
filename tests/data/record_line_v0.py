"""Record episodes of DiffDriveLine-v0 at revision cbc96de (before the env was made of terms)."""
import numpy as np, gymnasium as gym, diffdrive_gym
out = {}
for case, (seed, opts) in enumerate([(0, None), (7, {"motor_constants": (1.0, 0.99), "initial_pose": (0.0, 0.0, 0.0)}), (123, None)]):
    env = gym.make("DiffDriveLine-v0")
    obs, info = env.reset(seed=seed, options=opts)
    rng = np.random.default_rng(seed)
    O=[obs]; R=[]; S=[]; E=[]
    for t in range(400):
        a = np.clip(rng.normal(0.45, 0.3, 2), -1, 1).astype(np.float32) if case != 1 else np.array([0.5, 0.5], np.float32)
        obs, r, term, trunc, info = env.step(a)
        O.append(obs); R.append(r); S.append([term, trunc]); E.append([info["cross_track_error"], info["heading_error"], info["speed"]])
        if term or trunc: break
    out[f"obs_{case}"]=np.array(O); out[f"reward_{case}"]=np.array(R); out[f"done_{case}"]=np.array(S); out[f"errors_{case}"]=np.array(E)
venv = gym.make_vec("DiffDriveLine-v0", num_envs=4)
obs, _ = venv.reset(seed=5)
rng = np.random.default_rng(5)
O=[obs]; R=[]; T=[]; U=[]
for t in range(300):
    a = np.clip(rng.normal(0.5, 0.6, (4, 2)), -1, 1)
    obs, r, term, trunc, info = venv.step(a)
    O.append(obs); R.append(r); T.append(term); U.append(trunc)
out["vec_obs"]=np.array(O); out["vec_reward"]=np.array(R); out["vec_terminated"]=np.array(T); out["vec_truncated"]=np.array(U)
print({k: v.shape for k, v in out.items()}, out["vec_terminated"].sum())
np.savez_compressed("tests/data/line_v0_cbc96de.npz", **out)
