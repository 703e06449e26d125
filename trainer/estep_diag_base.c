/* The diagonal E-step kernel for the base instruction set (trainer/estep_diag.h). */
#define EF_ESTEP_DIAG ef_estep_diag_base
#include "trainer/estep_diag.h"
