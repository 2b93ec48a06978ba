SetFactory("OpenCASCADE");
Rectangle(1) = {0, 0, 0, 1, 1};
Disk(2) = {0.3, 0.3, 0, 0.12};
Rectangle(3) = {0.55, 0.5, 0, 0.3, 0.2};
BooleanDifference{ Surface{1}; Delete; }{ Surface{2}; Surface{3}; Delete; }
Mesh.CharacteristicLengthMax = 0.15;
