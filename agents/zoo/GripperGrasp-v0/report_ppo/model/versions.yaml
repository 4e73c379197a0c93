sb3_system_info:
  OS: 'Linux-6.18.44-fc-v2633-x86_64-with-glibc2.36 # 1 SMP PREEMPT_DYNAMIC @0'
  Python: 3.11.7
  Stable-Baselines3: 2.9.2
  PyTorch: 2.13.0+cpu
  GPU Enabled: 'False'
  Numpy: 2.4.6
  Cloudpickle: 2.1.0
  Gymnasium: 1.4.0
packages:
  impedance_envs: 0.1.0
  stable-baselines3: 2.9.2
  gymnasium: 1.4.0
  torch: 2.13.0+cpu
  numpy: 2.4.6
  numba: 0.68.1
  scipy: 1.17.1
  mujoco: 4.1.0
git_commit: c59d692f6bea8fb7d9c59bb5511429a34c388090
git_uncommitted_library_files: []
