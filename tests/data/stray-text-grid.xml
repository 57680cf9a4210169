<Grid>\n"
   stray words between slots
   <Position X="3.0" Y="11.0"  Dir="0.0"/>
   more "text"
   <Position X="25" Y="1.5" Dir="-90"/>
</Grid>
