# The last MBConv blocks of a pretrained backbone and the head (`train --train-blocks K`), on
# cached activations: a batch is 16 places (their 8 views each), the loss on the fused views.
# About 8 passes over 1400 training places; the rate drops tenfold for the last quarter.
# Gradients are 3-13 long in the first steps; clipping them at 5 keeps a bad batch from
# throwing the pretrained blocks off (at base_lr 0.01 without it, one run collapsed to a
# constant output after 20 iterations).
base_lr: 0.005
lr_policy: step
gamma: 0.1
stepsize: 525
momentum: 0.9
weight_decay: 0.0005
max_iter: 700
test_interval: 100
batch_size: 16
clip_gradients: 5.0
