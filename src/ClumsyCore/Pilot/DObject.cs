namespace ClumsyCore;

/// <summary>
/// The commanded state of one steering-wheel drive — wheel speed <see cref="vCmd"/> (mm/s) and
/// steering angle <see cref="angleCmd"/> (rad) — that a drive link (or the simulator) sends on.
/// </summary>
/// <remarks>
/// <para>Create it with <see cref="PilotBase.AddDrive"/>; it is a <see cref="DriveWriter"/>, so
/// <see cref="PilotBase.DriveStop"/> zeroes it and a stopping DriveTask cannot write it again.</para>
/// <para><b>Output.</b> With an <see cref="IDriveOutput"/> attached (<see cref="AttachOutput"/>), every
/// accepted command and every zeroing is pushed to it synchronously, in order, on the writing
/// thread, and the pilot sends it a keep-alive on every control cycle of a running DriveTask.</para>
/// <para>Any thread may read or write. <see cref="Set"/> writes both values atomically;
/// <see cref="Read"/> reads both atomically.</para>
/// </remarks>
public sealed class DObject : DriveWriter
{
    /// <summary>Keeps the output's calls of this drive in order and never overlapping; taken before, never under, <see cref="DriveWriter.WriterLock"/>.</summary>
    private readonly Lock _outputLock = new();

    /// <summary>Commanded wheel speed, mm/s.</summary>
    private double _v;

    /// <summary>Commanded steering angle, rad.</summary>
    private double _angle;

    /// <summary>Where commands go on to the motor, or null.</summary>
    private IDriveOutput? _output;

    internal DObject(PilotBase pilot, string name)
        : base(pilot, name)
    {
    }

    /// <summary>
    /// Commanded drive-wheel speed in mm/s (negative drives backwards). A write while a stop is in
    /// progress is refused (the value stays zero).
    /// </summary>
    /// <exception cref="ArgumentOutOfRangeException">Set to NaN or an infinity.</exception>
    public double vCmd
    {
        get => Read().Speed;
        set
        {
            RequireFinite(value, "speed", "mm/s");
            Write(static st => st.Self._v = st.value, (Self: this, value));
        }
    }

    /// <summary>Commanded steering angle in radians (0 straight ahead, positive turns left).</summary>
    /// <exception cref="ArgumentOutOfRangeException">Set to NaN or an infinity.</exception>
    public double angleCmd
    {
        get => Read().Angle;
        set
        {
            RequireFinite(value, "angle", "radians");
            Write(static st => st.Self._angle = st.value, (Self: this, value));
        }
    }

    /// <summary>Whether the drive commands no motion (speed 0). <see cref="DriveWriter.Zero"/> also sets the angle to 0.</summary>
    public override bool IsZero => Read().Speed == 0;

    /// <summary>The output this drive pushes its commands to, or null.</summary>
    public IDriveOutput? Output => Volatile.Read(ref _output);

    /// <summary>
    /// Connects this drive to its motor controller: from now on every accepted command and every
    /// zeroing is pushed to <paramref name="output"/>, and the pilot sends it a keep-alive every
    /// control cycle. The drive's current command is pushed at once.
    /// </summary>
    /// <param name="output">The output.</param>
    /// <exception cref="ArgumentNullException"><paramref name="output"/> is null.</exception>
    /// <exception cref="InvalidOperationException">An output is attached already.</exception>
    /// <remarks>If pushing the current command throws, the output is not attached and the exception propagates.</remarks>
    public void AttachOutput(IDriveOutput output)
    {
        ArgumentNullException.ThrowIfNull(output);
        lock (_outputLock)
        {
            if (Volatile.Read(ref _output) is not null)
            {
                throw new InvalidOperationException($"Drive '{Name}' of pilot '{Pilot.Name}' already has an output attached.");
            }

            PushStateLocked(output);
            Volatile.Write(ref _output, output); // only once it has heard the drive's state
        }

        Pilot.OutputAttached(this);
    }

    /// <summary>Writes speed and angle atomically.</summary>
    /// <param name="speed">mm/s, finite.</param>
    /// <param name="angle">rad, finite.</param>
    /// <returns>True if written, false if refused because a stop is in progress.</returns>
    /// <exception cref="ArgumentOutOfRangeException">A value is NaN or infinite.</exception>
    public bool Set(double speed, double angle)
    {
        RequireFinite(speed, nameof(speed), "mm/s");
        RequireFinite(angle, nameof(angle), "radians");
        return Write(static s => s.Self.Store(s.speed, s.angle), (Self: this, speed, angle));
    }

    /// <summary>Reads speed and angle atomically.</summary>
    /// <returns>(mm/s, rad).</returns>
    public (double Speed, double Angle) Read()
    {
        lock (WriterLock)
        {
            return (_v, _angle);
        }
    }

    /// <summary>Sends the output a keep-alive, in order with the drive's commands (the pilot calls it every control cycle).</summary>
    internal void KeepAlive()
    {
        if (Volatile.Read(ref _output) is not { } output)
        {
            return;
        }

        EnterOutput();
        try
        {
            // Checked again under the output lock: a stop closes the gate before its zero takes this
            // lock, so no keep-alive follows the zero.
            if (Pilot.WritesAllowed())
            {
                output.KeepAlive();
            }
        }
        finally
        {
            _outputLock.Exit();
        }
    }

    /// <inheritdoc/>
    protected override void ZeroCore()
    {
        _v = 0;
        _angle = 0;
    }

    /// <inheritdoc/>
    protected override void OnZeroed()
    {
        if (Volatile.Read(ref _output) is not { } output)
        {
            return;
        }

        // After the in-memory zero: a command accepted before the stop holds this lock while it is
        // pushed, so the output sees it before this zero, and no command of the stopping task after.
        lock (_outputLock)
        {
            output.Zero();
        }
    }

    /// <summary>A write through the gate, pushed to the output when accepted.</summary>
    private bool Write<TState>(Action<TState> apply, TState state)
    {
        if (Volatile.Read(ref _output) is not { } output || !Pilot.WritesAllowed())
        {
            // No output, or refused anyway: never waits on the output.
            bool written = TryWrite(apply, state);
            if (written && Volatile.Read(ref _output) is { } attached)
            {
                PushCurrent(attached); // an output was attached meanwhile: it must hear this command too
            }

            return written;
        }

        EnterOutput();
        try
        {
            if (!TryWrite(apply, state))
            {
                return false;
            }

            (double v, double a) = Read();
            output.Command(v, a);
            return true;
        }
        finally
        {
            _outputLock.Exit();
        }
    }

    /// <summary>
    /// Takes the output lock for a command or keep-alive, waiting at most the watchdog's timeout: an
    /// output call that hangs (a zeroing stuck in a dead link) must not hang the movement too.
    /// </summary>
    /// <exception cref="TimeoutException">The output stayed busy for the whole timeout.</exception>
    private void EnterOutput()
    {
        if (_outputLock.TryEnter())
        {
            return;
        }

        TimeSpan bound = DriveClock.ToTimeSpan(Pilot.WatchedTimeoutNs);
        if (!_outputLock.TryEnter(bound))
        {
            throw new TimeoutException($"Drive '{Name}' of pilot '{Pilot.Name}': its output has been busy for {bound.TotalMilliseconds:0.###} ms (an earlier call to it has not returned); the command was not sent.");
        }
    }

    /// <summary>Pushes the drive's current state to <paramref name="output"/>, in order with its other calls.</summary>
    private void PushCurrent(IDriveOutput output)
    {
        EnterOutput();
        try
        {
            PushStateLocked(output);
        }
        finally
        {
            _outputLock.Exit();
        }
    }

    /// <summary>Sends the drive's current state (a zero or a command) to <paramref name="output"/>; the caller holds the output lock.</summary>
    private void PushStateLocked(IDriveOutput output)
    {
        (double v, double a) = Read();
        if (v == 0 && a == 0)
        {
            output.Zero();
        }
        else
        {
            output.Command(v, a);
        }
    }

    private void RequireFinite(double value, string name, string unit)
    {
        if (!double.IsFinite(value))
        {
            throw new ArgumentOutOfRangeException(name, value, $"Drive '{Name}': the {name} command must be a finite number of {unit}.");
        }
    }

    private void Store(double speed, double angle)
    {
        _v = speed;
        _angle = angle;
    }
}
