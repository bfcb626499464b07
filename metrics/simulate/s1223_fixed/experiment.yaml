controller: fixed
decides_with_rom: false
iteration: s1223
model_variant: s1223
