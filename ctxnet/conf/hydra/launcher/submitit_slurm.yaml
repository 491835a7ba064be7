# SLURM launcher for sweeps (python train.py -m hydra/launcher=submitit_slurm encoder=mlp,cnn1d,tcn).
# Needs `pip install hydra-submitit-launcher` on the cluster's login node; every job of the
# sweep becomes one SLURM array task. Set the partition (and account/qos) of your cluster:
#   hydra.launcher.partition=gpu hydra.launcher.gpus_per_node=1 trainer=gpu
# Keys are those of hydra_plugins.hydra_submitit_launcher.config.SlurmQueueConf.
_target_: hydra_plugins.hydra_submitit_launcher.submitit_launcher.SlurmLauncher
submitit_folder: ${hydra.sweep.dir}/.submitit/%j
timeout_min: 120
cpus_per_task: 4
gpus_per_node: null
tasks_per_node: 1
mem_gb: 16
nodes: 1
name: ${hydra.job.name}
partition: null
qos: null
comment: null
constraint: null
exclude: null
gres: null
cpus_per_gpu: null
gpus_per_task: null
mem_per_gpu: null
mem_per_cpu: null
account: null
signal_delay_s: 120
max_num_timeout: 0
additional_parameters: {}
array_parallelism: 256
setup: null
