# Residual PPO-Lagrangian over the envelope agent (hsr_gym.agents.residual: the policy sees the envelope
# agent's action and adds a correction to it) on the scenarios of the default evaluation suite
# (configs/eval/default.yaml), its episodes drawn from seeds disjoint from the suite's (docs/training.md). hsr-gym train only: the RL Zoo passes
# env_kwargs to gym.make, which has no suite argument.
#   hsr-gym train --config configs/train/ppo_suite_residual.yaml --out runs/ppo-suite-res --seed 0
hsr_gym/CrosswindSpeed-v1:
  n_envs: 64
  n_timesteps: 1000000
  policy: MlpPolicy
  policy_kwargs:
    net_arch: [64, 64]
    log_std_init: -1.5          # std 0.22 on the [-1, 1] action: at SB3's default (0, std 1) the mean drifts past +1 and the noise does the braking (docs/training.md)
  normalize:
    norm_obs: true
    norm_reward: true
    clip_reward: 1000.0           # not VecNormalize's 10: a normalised overturn (-1000) must not be clipped
  n_steps: 64
  batch_size: 1024
  n_epochs: 5
  gamma: 0.995
  gae_lambda: 0.95
  learning_rate: lin_3e-4
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  env_kwargs:
    suite: default                # 7 scenarios: 10 or 9 of the 64 sub-environments each
  # PPO-Lagrangian (hsr_gym.agents.lagrangian): reward r - lambda * info["cost"], and once per rollout
  # lambda <- max(0, lambda + lr_lambda * (mean episode cost - cost_limit)); cost = excursion intervals.
  vec_env_wrapper:
    - hsr_gym.agents.lagrangian.LagrangianCostWrapper:
        cost_limit: 0.01
        lr_lambda: 50.0           # faster than the from-scratch runs' 20, and started at 200: the residual
        lambda_init: 200.0        # starts at the envelope agent's cost, so lambda must bind at once (docs/training.md)
        lambda_max: 1000.0
    # the envelope agent's action a_e appended to the observation; the environment gets clip(a_e + scale a_p, -1, 1)
    - hsr_gym.agents.residual.EnvelopeResidualWrapper:
        scale: 0.5                # a correction of up to half the line speed (1.0 ran faster and riskier: docs/training.md)
        table: env_agent
  callback: hsr_gym.agents.lagrangian.LagrangianCallback
