<robot name="box"><link name="base"><inertial><mass value="1"/></inertial></link></robot>
