controller: fixed
decides_with_rom: false
iteration: '2026'
model_variant: s1223
