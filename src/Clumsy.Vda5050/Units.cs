namespace Clumsy.Vda5050;

/// <summary>
/// The one place where VDA 5050 units meet Clumsy's: the protocol speaks metres, m/s and radians
/// in [−π, π]; Clumsy speaks millimetres, mm/s and radians (unwrapped). Every conversion between
/// a message and a pilot goes through here.
/// </summary>
/// <remarks><b>Threads.</b> Pure functions; any thread.</remarks>
public static class Units
{
    /// <summary>Millimetres per metre.</summary>
    public const double MillimetresPerMetre = 1000;

    /// <summary>Metres (or m/s) to millimetres (or mm/s).</summary>
    /// <param name="metres">A length in m, or a speed in m/s.</param>
    /// <returns>The same in mm, or mm/s.</returns>
    public static double ToMillimetres(double metres) => metres * MillimetresPerMetre;

    /// <summary>Millimetres (or mm/s) to metres (or m/s).</summary>
    /// <param name="millimetres">A length in mm, or a speed in mm/s.</param>
    /// <returns>The same in m, or m/s.</returns>
    public static double ToMetres(double millimetres) => millimetres / MillimetresPerMetre;

    /// <summary>An angle wrapped into [−π, π], as the protocol wants it.</summary>
    /// <param name="radians">Any finite angle, rad.</param>
    /// <returns>The same direction in [−π, π].</returns>
    public static double NormalizeAngle(double radians)
    {
        double a = Math.IEEERemainder(radians, 2 * Math.PI);
        return Math.Clamp(a, -Math.PI, Math.PI);
    }

    /// <summary>The signed smallest difference <paramref name="a"/> − <paramref name="b"/>, in [−π, π].</summary>
    /// <param name="a">An angle, rad.</param>
    /// <param name="b">An angle, rad.</param>
    /// <returns>rad.</returns>
    public static double AngleDifference(double a, double b) => NormalizeAngle(a - b);
}
