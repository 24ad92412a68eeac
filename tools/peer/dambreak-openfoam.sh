#!/bin/bash
# dambreak-openfoam.sh N [SIGMA NU] — the peer run behind docs/water.md's
# "interFoam" dam-break table: Martin & Moyce's n^2 = 2 column (a = 2.25 in)
# in OpenFOAM's interFoam (VOF, water and air), N cells across the column,
# in a channel 16 a long and 2.5 a high, one cell deep.  The walls are
# thaw's: the floor no-slip, the back and end walls free-slip.
# SIGMA (N/m, default 0: thaw's test runs without tension) and NU (m^2/s,
# default 1.79e-6, thaw's water) are the water's.  Needs Debian's openfoam
# package (not a thaw dependency; CI never runs this).  Prints Z(T) and the
# residual height H(T) every 2.5 ms, then the errors against Martin & Moyce.
# The case is written to a temporary folder and removed at the end; at 48
# cells it runs 32 min on one core.
set -eu
N=${1:?usage: dambreak-openfoam.sh N [SIGMA NU]}
case $N in '' | *[!0-9]*) echo "dambreak-openfoam: N must be a whole number, not '$N'" >&2; exit 2 ;; esac
SIG=${2:-0}
NU=${3:-1.79e-6}
here=$(cd "$(dirname "$0")" && pwd)
d=$(mktemp -d)
trap 'rm -rf "$d"' EXIT
export WM_PROJECT_DIR=/usr/share/openfoam FOAM_ETC=/usr/share/openfoam/etc

A=0.05715
num() { python3 -c "print($1)"; }
LX=$(num "16*$A") LY=$(num "2.5*$A") DZ=$(num "$A/$N") H=$(num "2*$A")
NX=$((16 * N)) NY=$(num "int(2.5*$N+0.5)")
mkdir -p "$d/system" "$d/constant" "$d/0"
foam_header() { printf 'FoamFile { version 2.0; format ascii; class %s; object %s; }\n' "$1" "$2"; }

{ foam_header dictionary blockMeshDict; cat <<E; } >"$d/system/blockMeshDict"
scale 1;
vertices ( (0 0 0) ($LX 0 0) ($LX $LY 0) (0 $LY 0) (0 0 $DZ) ($LX 0 $DZ) ($LX $LY $DZ) (0 $LY $DZ) );
blocks ( hex (0 1 2 3 4 5 6 7) ($NX $NY 1) simpleGrading (1 1 1) );
edges ();
boundary (
  floor { type wall; faces ( (0 1 5 4) ); }
  sides { type wall; faces ( (0 4 7 3) (1 2 6 5) ); }
  atmosphere { type patch; faces ( (3 7 6 2) ); }
  frontBack { type empty; faces ( (0 3 2 1) (4 5 6 7) ); }
);
E
# to T = 9.27 (t = 0.50 s); Courant 0.25
{ foam_header dictionary controlDict; cat <<E; } >"$d/system/controlDict"
application interFoam; startFrom startTime; startTime 0; stopAt endTime; endTime 0.50;
deltaT 1e-5; writeControl adjustableRunTime; writeInterval 0.0025; purgeWrite 0;
writeFormat ascii; writePrecision 6; writeCompression on; timeFormat general; timePrecision 6;
runTimeModifiable no; adjustTimeStep yes; maxCo 0.25; maxAlphaCo 0.25; maxDeltaT 1e-3;
E
{ foam_header dictionary fvSchemes; cat <<E; } >"$d/system/fvSchemes"
ddtSchemes { default Euler; }
gradSchemes { default Gauss linear; }
divSchemes { div(rhoPhi,U) Gauss linearUpwind grad(U); div(phi,alpha) Gauss vanLeer;
  div(phirb,alpha) Gauss linear; div(((rho*nuEff)*dev2(T(grad(U))))) Gauss linear; }
laplacianSchemes { default Gauss linear corrected; }
interpolationSchemes { default linear; }
snGradSchemes { default corrected; }
E
{ foam_header dictionary fvSolution; cat <<E; } >"$d/system/fvSolution"
solvers {
  "alpha.water.*" { nAlphaCorr 2; nAlphaSubCycles 1; cAlpha 1; MULESCorr yes; nLimiterIter 5;
    solver smoothSolver; smoother symGaussSeidel; tolerance 1e-8; relTol 0; }
  "pcorr.*" { solver PCG; preconditioner DIC; tolerance 1e-5; relTol 0; }
  p_rgh { solver PCG; preconditioner DIC; tolerance 1e-7; relTol 0.05; }
  p_rghFinal { solver PCG; preconditioner DIC; tolerance 1e-7; relTol 0; }
  "(U|UFinal)" { solver smoothSolver; smoother symGaussSeidel; tolerance 1e-6; relTol 0; }
}
PIMPLE { momentumPredictor no; nOuterCorrectors 1; nCorrectors 3; nNonOrthogonalCorrectors 0; }
relaxationFactors { equations { ".*" 1; } }
E
{ foam_header dictionary setFieldsDict; cat <<E; } >"$d/system/setFieldsDict"
defaultFieldValues ( volScalarFieldValue alpha.water 0 );
regions ( boxToCell { box (-1 -1 -1) ($A $H 1); fieldValues ( volScalarFieldValue alpha.water 1 ); } );
E
{ foam_header dictionary transportProperties; cat <<E; } >"$d/constant/transportProperties"
phases (water air);
water { transportModel Newtonian; nu $NU; rho 1000; }
air { transportModel Newtonian; nu 1.48e-05; rho 1.2; }
sigma $SIG;
E
{ foam_header uniformDimensionedVectorField g; echo 'dimensions [0 1 -2 0 0 0 0]; value (0 -9.80665 0);'; } >"$d/constant/g"
{ foam_header dictionary turbulenceProperties; echo 'simulationType laminar;'; } >"$d/constant/turbulenceProperties"
{ foam_header volScalarField alpha.water; cat <<E; } >"$d/0/alpha.water"
dimensions [0 0 0 0 0 0 0]; internalField uniform 0;
boundaryField { "(floor|sides)" { type zeroGradient; } atmosphere { type inletOutlet; inletValue uniform 0; value uniform 0; }
  frontBack { type empty; } }
E
{ foam_header volScalarField p_rgh; cat <<E; } >"$d/0/p_rgh"
dimensions [1 -1 -2 0 0 0 0]; internalField uniform 0;
boundaryField { "(floor|sides)" { type fixedFluxPressure; value uniform 0; } atmosphere { type totalPressure; p0 uniform 0; }
  frontBack { type empty; } }
E
{ foam_header volVectorField U; cat <<E; } >"$d/0/U"
dimensions [0 1 -1 0 0 0 0]; internalField uniform (0 0 0);
boundaryField { floor { type noSlip; } sides { type slip; } atmosphere { type pressureInletOutletVelocity; value uniform (0 0 0); }
  frontBack { type empty; } }
E

keep() { trap - EXIT; echo "dambreak-openfoam: $1; the case is left in $d" >&2; exit 1; }
(cd "$d" && blockMesh >log.blockMesh 2>&1 && setFields >log.setFields 2>&1 &&
	interFoam >log.interFoam 2>&1) || keep "OpenFOAM failed (log.* there)"
python3 "$here/dambreak_front.py" "$d" "$NX" "$NY" || keep "reading the fields failed"
