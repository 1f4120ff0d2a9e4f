#!/usr/bin/env python3
"""Writes configs/<task>_{ibrl,rft,iql,bc}[_cpu].toml and configs/variants/ from the official
per-task values of the DGN fork (release/cfgs/robomimic_rl/*_state_{ibrl,rft}.yaml,
release/cfgs/robomimic_bc/*_state.yaml, iql_configs/*.yaml). The configs are committed; this
script only documents where each number comes from, and reproduces the committed files byte for
byte (`python3 tools/gen_baseline_configs.py && git diff --exit-code configs`). No dependencies."""
import os

TASKS = {
    # task: horizon, warm-up episodes, cpu env-step budget (as the shipped rlpd/dgn cpu configs)
    "lift": (200, 20, 100_000),
    "can": (200, 40, 100_000),
    "square": (300, 50, 200_000),
    "tool_hang": (900, 50, 300_000),
}
# §2.10: ibrl demos / steps / log_per_step
IBRL = {"lift": (50, 1_400_000, 50_000), "can": (10, 200_000, 10_000),
        "square": (50, 300_000, 10_000), "tool_hang": (50, 1_400_000, 50_000)}
# §2.10: rft demos / steps (log_per_step 10 000, the common YAML value)
RFT = {"lift": (10, 200_000), "can": (10, 200_000), "square": (50, 300_000), "tool_hang": (50, 300_000)}
# §4: iql demos / steps / log_per_step; ToolHang has no official IQL config (Square's values).
# Lift's 5000 is the offline phase's evaluation interval (train_iql.py:540-545), not its yaml's
# log_per_step of 10 000 (issue 23).
IQL = {"lift": (10, 200_000, 5_000), "can": (50, 550_000, 5_000),
       "square": (50, 550_000, 12_500), "tool_hang": (50, 550_000, 12_500)}
# §3: BC num_data / num_epoch
BC = {"lift": (10, 10), "can": (10, 10), "square": (50, 20), "tool_hang": (200, 30)}

HEAD = {
    "ibrl": "IBRL (TD3 acting and bootstrapping with a soft choice between its actor and a frozen BC\n"
            "# policy; actor dropout 0.5) on {task}, with the official state YAML values\n"
            "# (release/cfgs/robomimic_rl/{task}_state_ibrl.yaml). The BC policy is\n"
            "# trained first inside the run (bc/), with the fork's robomimic_bc/{task}_state.yaml values.",
    "rft": "RFT (TD3 from a BC-pretrained actor with a ratio-weighted BC term) on {task}, with the\n"
           "# official state YAML values (release/cfgs/robomimic_rl/{task}_state_rft.yaml;\n"
           "# train_rl.py:550-576). The ratio's reference policy is the randomly initialised actor, as the official\n"
           "# state configs run it (rft.reference = \"init\"; see dgn-core/src/rft.rs).",
    "iql": "IQL (25k offline updates on the demos, then one update per env step online) on {task},\n"
           "# with the official values (iql_configs/{task}.yaml, README β = 3, expectile 0.8).",
    "iql_tool_hang": "IQL (25k offline updates on the demos, then one update per env step online) on "
                     "{task},\n# with the official values: there is no iql_configs/tool_hang.yaml, so "
                     "these are Square's (iql_configs/square.yaml), with README β = 3, expectile 0.8.",
    "bc": "Behaviour cloning on {task} with the DGN fork's values (release/cfgs/robomimic_bc/\n"
          "# {task}_state.yaml): `steps` is informational (epochs × epoch_len).",
}
CPU_NOTE = ("# The `cpu` variant of {stem}.toml: 3x256 nets instead of 3x1024 (NetsConfig::cpu\n"
            "# explains the choice), a shorter budget, denser evaluation on 50 episodes. Everything\n"
            "# else is the official value.\n")


def bc_section(task, epochs, demos):
    kv = {"epochs": epochs}
    if task == "tool_hang":
        # bc/dataset.py:26,186 evaluates at eval_episode_len: 300, and 900 in ToolHang's yaml.
        kv["eval_horizon"] = "900  # eval_episode_len (ToolHang's BC yaml; 300 elsewhere)"
    kv["num_demos"] = demos
    return kv


def body(task, algo, cpu):
    horizon, warm, cpu_steps = TASKS[task]
    lines = {"task": f'"{task}"', "algo": f'"{algo}"', "preset": '"cpu"' if cpu else '"paper"',
             "seed": "1"}
    sections = []
    if algo == "ibrl":
        demos, steps, log = IBRL[task]
        bc_demos, bc_epochs = BC[task]
        lines.update(steps=steps, eval_every=log, eval_episodes=50, warmup_episodes=warm)
        lines["actor_dropout"] = "0.5"
        sections.append(("td3", {"mix_rate": "1.0"}))
        sections.append(("bc", bc_section(task, bc_epochs, bc_demos)))
    elif algo == "rft":
        demos, steps = RFT[task]
        lines.update(steps=steps, eval_every=10_000, eval_episodes=50, warmup_episodes=warm)
        sections.append(("td3", {"mix_rate": "1.0"}))
    elif algo == "iql":
        demos, steps, log = IQL[task]
        lines.update(steps=steps, eval_every=log, eval_episodes=100, warmup_episodes=0)
        if task == "lift" and not cpu:
            lines["eval_every"] = ("5000   # as the offline phase evaluates, every 5000 updates "
                                   "(train_iql.py:540-545)")
    else:  # bc
        demos, epochs = BC[task]
        lines.update(steps=epochs * 10_000, eval_every=10_000, eval_episodes=50, warmup_episodes=0)
        sections.append(("bc", bc_section(task, epochs, demos)))
    if cpu:
        if algo != "bc":
            lines["steps"] = min(int(lines["steps"]), cpu_steps)
            lines["eval_every"] = 2500
        lines["eval_episodes"] = 50
    lines.update(horizon=horizon, threads=0,
                 checkpoint_every=5000 if cpu else 25_000, exploration_std="0.1")
    out = "".join(f"{k} = {v}\n" for k, v in lines.items())
    if cpu and algo in ("ibrl", "bc") and BC[task][0] > 50:
        # The default generated dataset holds 50 demos (src/demos.rs DEFAULT_NUM_DEMOS).
        for name, kv in sections:
            if name == "bc":
                kv["num_demos"] = "50  # official 200; the default dataset has 50"
        if algo == "bc":
            demos = 50
    out += ('\n[demos]\npath = ""        # empty: the task\'s default dataset (generated on first '
            f'use, see README)\nnum = {demos}\nfilter = ""\n')
    for name, kv in sections:
        out += f"\n[{name}]\n" + "".join(f"{k} = {v}\n" for k, v in kv.items())
    return out


def main():
    root = os.path.join(os.path.dirname(__file__), "..", "configs")
    for task in TASKS:
        for algo in ["ibrl", "rft", "iql", "bc"]:
            for cpu in [False, True]:
                stem = f"{task}_{algo}"
                key = "iql_tool_hang" if (algo, task) == ("iql", "tool_hang") else algo
                head = "# " + HEAD[key].format(task=task) + "\n"
                if cpu:
                    head = CPU_NOTE.format(stem=stem)
                path = os.path.join(root, stem + ("_cpu" if cpu else "") + ".toml")
                with open(path, "w") as f:
                    f.write(head + body(task, algo, cpu))
    # Fig. 4 variants, as config values.
    var = os.path.join(root, "variants")
    os.makedirs(var, exist_ok=True)
    for task in TASKS:
        for cpu in [False, True]:
            sfx = "_cpu" if cpu else ""
            src = open(os.path.join(root, f"{task}_ibrl{sfx}.toml")).read()
            with open(os.path.join(var, f"{task}_ibrl_underfit{sfx}.toml"), "w") as f:
                f.write(f"# Fig. 4's underfit BC: {task}_ibrl{sfx}.toml with 2 BC epochs (20k updates)\n"
                        "# instead of the task's full schedule. The paper does not give the count.\n"
                        + src.replace(f"epochs = {BC[task][1]}", "epochs = 2"))
            src = open(os.path.join(root, f"{task}_dgn{sfx}.toml")).read()
            src = src.replace('exploration_std = 0.1\n', 'exploration_std = 0.1\nactor_dropout = 0.5\n')
            with open(os.path.join(var, f"{task}_dgn_dropout{sfx}.toml"), "w") as f:
                f.write(f"# Fig. 4: DGN with actor dropout 0.5, on IBRL's actor architecture\n"
                        f"# ({task}_dgn{sfx}.toml plus actor_dropout = 0.5).\n" + src)


main()
