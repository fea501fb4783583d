<?xml version="1.0"?>
<robot name="zero"><link name="base"/><joint name="f" type="fixed"><parent link="base"/><child link="tip"/><origin xyz="0.5 0 0"/></joint><link name="tip"/></robot>
