// Fig. 11 stand-in: an L bracket (base plate and upright) with a bolt hole in
// each, fitting in [-1, 1]^3.
SetFactory("OpenCASCADE");
Box(1) = {-1, -0.6, -1, 2, 1.2, 0.5};
Box(2) = {-1, -0.6, -1, 0.5, 1.2, 2};
BooleanUnion(3) = { Volume{1}; Delete; }{ Volume{2}; Delete; };
Cylinder(4) = {0.35, 0, -1.1, 0, 0, 0.7, 0.3};
Cylinder(5) = {-1.1, 0, 0.35, 0.7, 0, 0, 0.3};
BooleanDifference{ Volume{3}; Delete; }{ Volume{4}; Volume{5}; Delete; }
Mesh.CharacteristicLengthMax = 0.22;
Mesh.CharacteristicLengthMin = 0.1;
