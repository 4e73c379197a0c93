sb3_system_info:
  OS: 'Linux-7.3.0-fc-v793-x86_64-with-glibc2.36 # 1 SMP PREEMPT_DYNAMIC Tue Jan  1
    00:00:00 UTC 1980'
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
  mujoco: 4.2.0
git_commit: 84c13a2b99e85512f84311671a64055de0d844a6
git_uncommitted_library_files: []
