/*
 * Preload shim for Debian's xfoil: its gfortran runtime calls _gfortran_set_fpe() at start-up to enable
 * floating-point traps, and XFOIL then dies with SIGFPE at the first viscous point (harmless underflows and
 * divisions it relies on). Defining the symbol here, loaded first via LD_PRELOAD, turns the call into a no-op
 * so IEEE arithmetic proceeds as XFOIL was written for.
 */
void _gfortran_set_fpe(int flags)
{
    (void)flags;
}
