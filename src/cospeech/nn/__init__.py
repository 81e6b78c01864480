"""Pure-torch building blocks shared across families: the attention part, the network output."""
