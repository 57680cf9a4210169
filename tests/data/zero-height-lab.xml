<Lab Name="flat" Width="28" Height="0">
</Lab>
