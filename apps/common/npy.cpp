// filled by the npy work
