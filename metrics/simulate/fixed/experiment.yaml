controller: fixed
decides_with_rom: false
iteration: baseline
model_variant: iteration2
