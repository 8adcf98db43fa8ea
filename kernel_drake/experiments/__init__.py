"""The experiments: the paper's section 5, its figures and starts, the methods compared, online
stability, the force envelope, drilling and the hardware predictions."""
