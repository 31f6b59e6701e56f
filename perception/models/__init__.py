"""Place-classifier networks in plain `torch.nn`: the paper's AlexNet and pretrained backbones."""
