/* The diagonal E-step kernel for AVX-512 (x86-64-v4) (trainer/estep_diag.h). */
#define EF_ESTEP_DIAG ef_estep_diag_v4
#include "trainer/estep_diag.h"
