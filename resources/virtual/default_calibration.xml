<?xml version="1.0"?>
<opencv_storage>
<Kc type_id="opencv-matrix">
  <rows>3</rows>
  <cols>3</cols>
  <dt>f</dt>
  <data>
    1800. 0. 639.5 0. 1800. 511.5 0. 0. 1.</data></Kc>
<kc type_id="opencv-matrix">
  <rows>5</rows>
  <cols>1</cols>
  <dt>f</dt>
  <data>
    -0.08 0.12 0.0004 -0.0003 0.</data></kc>
<Kp type_id="opencv-matrix">
  <rows>3</rows>
  <cols>3</cols>
  <dt>f</dt>
  <data>
    1700. 0. 639.5 0. 1700. 640. 0. 0. 1.</data></Kp>
<kp type_id="opencv-matrix">
  <rows>5</rows>
  <cols>1</cols>
  <dt>f</dt>
  <data>
    -0.02 0. 0. 0. 0.</data></kp>
<Rp type_id="opencv-matrix">
  <rows>3</rows>
  <cols>3</cols>
  <dt>f</dt>
  <data>
    0.961523948 0 0.274721128 0.0454724156 0.986206083 -0.159153455 -0.270931647 0.165522091 0.948260766</data></Rp>
<Tp type_id="opencv-matrix">
  <rows>3</rows>
  <cols>1</cols>
  <dt>f</dt>
  <data>
    -153.843832 7.51750475 45.8318949</data></Tp>
<cam_error>0.</cam_error>
<proj_error>0.</proj_error>
<stereo_error>0.</stereo_error>
<frameWidth>1280</frameWidth>
<frameHeight>1024</frameHeight>
<screenResX>1280</screenResX>
<screenResY>800</screenResY>
</opencv_storage>
