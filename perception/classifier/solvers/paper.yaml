# The paper's Caffe solver (training the AlexNet-like CNN from scratch).
base_lr: 0.0001
lr_policy: step
gamma: 0.1
stepsize: 2000
momentum: 0.9
weight_decay: 0.0005
max_iter: 4000
test_interval: 500
batch_size: 32
