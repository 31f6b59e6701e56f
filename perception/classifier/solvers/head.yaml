# A linear head on cached, frozen backbone features: same policy, a larger base rate because
# only 1280×8 weights learn, from features of unit scale.
base_lr: 0.01
lr_policy: step
gamma: 0.1
stepsize: 1500
momentum: 0.9
weight_decay: 0.0005
max_iter: 2000
test_interval: 250
batch_size: 64
