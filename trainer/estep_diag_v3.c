/* The diagonal E-step kernel for AVX2 + FMA (x86-64-v3) (trainer/estep_diag.h). */
#define EF_ESTEP_DIAG ef_estep_diag_v3
#include "trainer/estep_diag.h"
